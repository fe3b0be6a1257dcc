; IF IN 2 on tests/data/bus3_io.ron: the dry run reads IN 2 OFF (ELSE).
POINT a = J(3, -2, 1)
IF IN 2 ON THEN
  MOVEJ a
ELSE
  MOVEJ J(-1, 2, 2)
END
