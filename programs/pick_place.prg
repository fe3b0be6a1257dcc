; Pick-and-place on schemes/arm6.ron: three parts from the pallet to three
; places beside it. The six positions were taught with the pendant (HOLD into
; the COORD arrays) and live in the positions file, not in this text.
USES "pick_place.positions.ron"

COORD PICK[3]                   ; where the parts lie, gripper pointing down
COORD PLACE[3]                  ; where they go
POINT clear = J(0, 20, 60, 0, 40, 0)

SPEED 1
HOME
GRIP OPEN
FOR i = 1 TO 3
  APPRO PICK[i] 60              ; 60 mm above the part, joint-interpolated
  MOVEL PICK[i] SPEED 1/4       ; straight down, slowly
  GRIP CLOSE
  DELAY 0.5                     ; let the fingers settle
  DEPARTS 60                    ; straight up along the tool z
  APPRO PLACE[i] 60
  MOVEL PLACE[i] SPEED 1/4
  GRIP OPEN
  DEPARTS 60
END
MOVEJ clear
PRINT "three parts placed"
