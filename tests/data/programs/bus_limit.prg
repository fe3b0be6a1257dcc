; The dry run fails (J1 beyond its 170 deg limit): `run` must not start.
POINT ok = J(2, 0, 0)
POINT far = J(200, 0, 0)
MOVEJ ok
MOVEJ far
