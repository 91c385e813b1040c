# Level 1 (the same as bot:level1): a slow chaser. It runs at the ball, never
# kicks and does not watch the walls, so it is often out of bounds. Only a ball
# right behind it (within 20° of straight back) it goes round instead of
# pushing it back towards its own goal.
# For the omni-wheel soccer robot (omni-soccer).

while True:
    turn = max(-60, min(60, -heading() * 0.8))   # keep facing the goal we attack
    seen = ball()
    if seen is None:
        drive(180, 22.5, turn)                   # back off slowly and look around
    else:
        direction = seen[0]
        if abs(direction) > 160:                 # right behind: go round it
            direction = direction + (45 if direction > 0 else -45)
        drive(direction, 45, turn)               # at the ball
    wait(20)
