; OUT 5 has no port in tests/data/bus3_io.ron.
POINT a = J(3, -2, 1)
MOVEJ a
OUT 5 ON
