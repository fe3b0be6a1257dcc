; Tool-frame relative moves on schemes/arm6.ron: drive a screw with the
; gripper pointing down. MOVE TOOL moves along / about the gripper's own
; axes (DZ = along the fingers), MOVE WORLD along the cell's axes.
POINT above = J(0, 80, 60, 0, -40, 0)   ; gripper pointing down over the fixture

SPEED 1/2
MOVEJ above
MOVE TOOL DZ 30                 ; 30 mm along the fingers: down onto the screw
GRIP CLOSE
LOOP 3
  MOVE TOOL RZ 60 DZ 2          ; turn about the finger axis while feeding 2 mm
END
GRIP OPEN
MOVE TOOL DZ -36                ; back out along the fingers
MOVE WORLD DY -40 DZ 20         ; to the next hole, in cell axes
MOVE TOOL RZ -180               ; unwind the wrist
HOME
