# Level 1 (the same as bot:level1): a slow chaser. It runs at the ball, never
# kicks and does not watch the walls, so it is often out of bounds.
# For the omni-wheel soccer robot (omni-soccer).

while True:
    turn = max(-60, min(60, -heading() * 0.8))   # keep facing the goal we attack
    seen = ball()
    if seen is None:
        drive(180, 20, turn)                     # back off slowly and look around
    else:
        drive(seen[0], 40, turn)                 # straight at the ball
    wait(20)
