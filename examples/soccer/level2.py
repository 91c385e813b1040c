# The careful striker of the earlier ladder: a detour round the ball, at speed 50.
# bot:level2 is now striker.py at speed 50 without a goalie (HAS_GOALIE = False),
# with a defender in slot 2 (the same with DEFENDS = True). This simpler program
# still beats level 1 on the Entry field (the soccer lessons' beat-level1).

from math import atan2, cos, degrees, radians, sin, sqrt

SPEED = 50
WALL = 14
PENALTY_AREA_BACK = 185   # more than this (cm) behind us: we are near the penalty area


def clear_of_walls(direction, speed, ball_direction=None):
    # Add up "push" arrows away from any wall the four distance sensors see close by.
    # A sensor pointing at the ball sees the ball, not a wall: skip it.
    x = speed * cos(radians(direction))
    y = speed * sin(radians(direction))
    for sensor, facing in [(0, 0), (1, 90), (2, 180), (3, -90)]:
        if ball_direction is not None and abs((ball_direction - facing + 540) % 360 - 180) < 30:
            continue
        gap = distance(sensor)
        if gap < WALL:
            push = (WALL - gap) / WALL * 100
            x = x - push * cos(radians(facing))
            y = y - push * sin(radians(facing))
    # Far up the field (lots of room behind): no further forward. A robot fully
    # inside the opponents' penalty area is out of bounds.
    if x > 0 and distance(2) > PENALTY_AREA_BACK:
        x = 0
    return degrees(atan2(y, x)), min(100, sqrt(x * x + y * y))


def look_for_ball(speed):
    # The ball is out of sight (far, or hidden behind a robot): back off towards our
    # goal, then sweep from side to side until it shows up. (A robot that stands still
    # for 15 s is called damaged.)
    if distance(2) > 45:
        return clear_of_walls(180, speed)
    sweep = 90 if (time() // 2000) % 2 == 0 else -90
    return clear_of_walls(sweep, speed)


while True:
    turn = max(-60, min(60, -heading() * 0.8))
    seen = ball()
    if seen is None:
        direction, speed = look_for_ball(SPEED / 2)
    else:
        ball_direction, strength = seen
        closeness = min(1, strength / 100)
        if abs(ball_direction) < 20:
            detour = ball_direction * 0.5
        elif ball_direction > 0:
            detour = 60 * closeness
        else:
            detour = -60 * closeness
        direction, speed = clear_of_walls(ball_direction + detour, SPEED, ball_direction)
        if abs(ball_direction) < 12 and strength > 65:
            kick()
    drive(direction, speed, turn)
    wait(20)
