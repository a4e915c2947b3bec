# Tests of rt/.
