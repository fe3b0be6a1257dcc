; IN 2 never comes on the emulator: the wait times out.
POINT a = J(3, -2, 1)
MOVEJ a
WAIT IN 2 ON TIMEOUT 0.5
MOVEJ J(0, 0, 0)
