# Chaser: run straight at the ball, kick when it is close in front.
# The same as the built-in bot:chaser. For the omni-wheel soccer robot (omni-soccer).
#
# heading() reads 0 when the robot faces the goal it attacks (the referee
# calibrates the compass at every kick-off), so turning by -heading() keeps
# it facing that goal while drive() moves it in any direction.

from math import atan2, cos, degrees, radians, sin, sqrt

SPEED = 60
WALL = 14   # closer than this (cm) to a wall, move away: touching it is out of bounds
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
        direction, speed = clear_of_walls(ball_direction, SPEED, ball_direction)
        if abs(ball_direction) < 15 and strength > 70:
            kick()
    drive(direction, speed, turn)
    wait(20)
