; Joint moves on tests/data/bus3.ron for the bus tests: small, so fast.
POINT a = J(3, -2, 1)
POINT b = J(-1, 2, 2)
SPEED 1
MOVEJ a
DELAY 0.2
MOVEJ b SPEED 1/2
