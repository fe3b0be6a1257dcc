; Machine tending on schemes/arm6.ron with loops and subroutines: visit four
; taught stations twice, signal the machine at each, and unload when the
; conveyor reports full. Joint moves only.
USES "cell_cycle.positions.ron"

COORD STATION[4]

SPEED 3/4
HOME
LOOP 2
  CALL visit_all
  IF IN 1 ON THEN               ; conveyor full?
    PRINT "conveyor full: unloading"
    CALL unload
  ELSE
    OUT 2 ON                    ; ask for more parts
  END
END
HOME SPEED 1
STOP

SUB visit_all
  FOR s = 1 TO 4
    MOVEJ STATION[s]
    CALL signal
  END
END

SUB signal
  OUT 1 ON                      ; tell the machine the arm is there
  WAIT IN 3 ON TIMEOUT 5        ; machine acknowledges
  DELAY 0.5
  OUT 1 OFF
END

SUB unload
  MOVEJ STATION[1] SPEED 1/2
  GRIP CLOSE
  MOVE JOINT J1 -30 J6 +45      ; swing aside, turn the part
  GRIP OPEN
  MOVE JOINT J1 +30 J6 -45
END
