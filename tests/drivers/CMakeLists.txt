# Tests of drivers/.
