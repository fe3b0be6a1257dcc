; On tests/data/bus3_wall.ron: J1 to 5 deg, clear of the wall in the dry run.
POINT near = J(5, 0, 0)
MOVEJ near
