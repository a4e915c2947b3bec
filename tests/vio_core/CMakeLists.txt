# Tests of vio_core/.
