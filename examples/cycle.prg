; The program of the README's teach example: three positions P[1..3] to
; be taught with HOLD (modarm teach), then run back and home.
USES "cycle.positions.ron"
COORD P[3]
SPEED 1/2
MOVEJ P[1]
MOVEJ P[2]
MOVEJ P[3]
HOME
