USES "untaught.positions.ron"
COORD SLOT[3]
MOVEJ SLOT[1]
FOR k = 1 TO 3
  MOVEJ SLOT[k]
END
