; WAIT IN 2 without a timeout on tests/data/bus3_io.ron: waits until Ctrl-C.
POINT a = J(3, -2, 1)
MOVEJ a
WAIT IN 2 ON
MOVEJ J(0, 0, 0)
