# fake: host-test twins of every hal/ interface.
