; Digital I/O on tests/data/bus3_io.ron: the emulator raises IN 1.
POINT a = J(3, -2, 1)
POINT b = J(-1, 2, 2)
MOVEJ a
OUT 1 ON
WAIT IN 1 ON TIMEOUT 5
GRIP CLOSE
MOVEJ b
