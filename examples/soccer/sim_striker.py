# Sim striker: for the Soccer Simulation league's robot (kit sim-cube: two wheels,
# no kicker, a GPS). It reads where it stands with position(), works out where the
# ball is from ball(), gets behind the ball on the line from the goal it attacks
# through the ball, and pushes the ball along that line into the goal.
#
# Coordinates: cm from the centre spot, +x towards the goal we attack, +y to our
# left; heading() = 0 faces that goal, positive = turned left. So the same program
# plays for yellow and blue and in both halves.
#
#   arena run soccer-sim --program yellow1=examples/soccer/sim_striker.py

from math import atan2, cos, degrees, radians, sin, sqrt

SPEED = 100          # percent of the motors' speed
GOAL_X = 75          # the goal line we attack: the field is 150 cm long
HALF_WIDTH = 65      # and 130 cm wide
BEHIND = 10          # how far behind the ball we line up (cm)
SIDE_STEP = 14       # how far beside the ball we pass when we must go round it
LINED_UP = 5         # this close to the line through the ball: push


def ball_distance(strength):
    # The IR receiver's strength falls with distance (100 touching, about 50 at
    # 40 cm): find the distance that gives this strength.
    near, far = 0.0, 300.0
    for _ in range(16):
        middle = (near + far) / 2
        at = 100 * (1 - middle / 300) / (1 + (middle / 50) ** 2)
        if at > strength:
            near = middle
        else:
            far = middle
    return (near + far) / 2


def angle_to(turn):
    # The same angle between -180 and 180 degrees.
    while turn > 180:
        turn -= 360
    while turn < -180:
        turn += 360
    return turn


def drive_towards(tx, ty, x, y, facing, speed):
    # Turn towards the point while driving: slow down for a sharp turn.
    turn = angle_to(degrees(atan2(ty - y, tx - x)) - facing)
    steer = max(-speed, min(speed, turn * 1.5))
    forward = speed * max(0, 1 - abs(turn) / 70)
    motors(forward - steer, forward + steer)


def inside(value, limit):
    return max(-limit, min(limit, value))


while True:
    x, y = position()
    facing = heading()
    seen = ball()
    if seen is None:
        # Hidden behind a robot: drive a wide circle until we see it again
        # (turning on the spot goes nowhere, and a robot that goes nowhere for
        # 15 s is moved to a neutral spot); nose against something, back off.
        if distance(0) < 4:
            motors(-70, -40)
            wait(300)
        else:
            motors(30, 80)
            wait(20)
        continue
    direction, strength = seen
    d = ball_distance(strength)
    angle = radians(facing + direction)
    bx, by = x + d * cos(angle), y + d * sin(angle)

    # The line from the middle of the goal through the ball: we want to be on it,
    # on the far side of the ball from the goal.
    gx, gy = bx - GOAL_X, by
    length = sqrt(gx * gx + gy * gy) or 1
    ux, uy = gx / length, gy / length          # from the goal towards the ball
    rx, ry = x - bx, y - by                    # from the ball to us
    along = rx * ux + ry * uy                  # > 0: we are behind the ball
    across = -rx * uy + ry * ux                # how far off the line we are

    if along > 0 and abs(across) < LINED_UP + along / 4:
        # Behind the ball and lined up: push it towards the goal.
        drive_towards(GOAL_X + 5, 0, x, y, facing, SPEED)
    elif along < 2 and abs(across) < SIDE_STEP:
        # Between the ball and the goal: go round the ball on our side of it.
        side = 1 if across >= 0 else -1
        tx = bx + ux * BEHIND - uy * side * SIDE_STEP
        ty = by + uy * BEHIND + ux * side * SIDE_STEP
        drive_towards(inside(tx, GOAL_X - 4), inside(ty, HALF_WIDTH - 5), x, y, facing, SPEED)
    else:
        # Get to the point behind the ball.
        tx, ty = bx + ux * BEHIND, by + uy * BEHIND
        drive_towards(inside(tx, GOAL_X - 4), inside(ty, HALF_WIDTH - 5), x, y, facing, SPEED)
    wait(20)
