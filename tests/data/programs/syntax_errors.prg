; several mistakes, all reported in one run
MOVJ PICK[1]
SPEED 2/3
FOR i = 1 TX 3
END
END
PRINT "unterminated
MOVE JOINT J2 +10 J2 -5
