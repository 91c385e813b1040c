# Striker: works out where it stands from its four distance sensors, gets behind
# the ball on the line from the ball to the goal it attacks, then pushes it along
# that line and kicks. Keeps off the walls (touching one is out of bounds), never
# goes fully into a penalty area, and stays out of its own when a goalie guards it.
# The same as the built-in bot:striker. For the omni-wheel soccer robot.
#
# Coordinates: cm from the centre spot, +x towards the goal we attack, +y to our
# left. Facing that goal (heading() = 0) the distance sensors look at the four
# walls: 0 front, 1 left, 2 back, 3 right.

from math import atan2, cos, degrees, radians, sin, sqrt

SPEED = 70
HAS_GOALIE = True      # a teammate guards our penalty area: keep out of it
DEFENDS = False        # a defender plays only in its own half

RADIUS = 10.5          # our robot's radius (cm)
BALL_CONTACT = RADIUS + 3.7   # from our middle to the ball's when they touch
HALF_LENGTH = 121.5    # half the field inside the walls (Lightweight 2025)
HALF_WIDTH = 91.0
GOAL_LINE = HALF_LENGTH - 12   # the goal line we attack
AREA_FRONT = GOAL_LINE - 25    # the front line of a penalty area (25 cm deep, 80 wide)
AREA_HALF_WIDTH = 40
GOAL_HALF_WIDTH = 30           # in front of a goal the end sensors see its crossbar
CROSSBAR = 11                  # the crossbar stands 11 cm in front of the end wall
WALL_MARGIN = 8                # room we keep from a wall
OWN_END_MARGIN = 25            # room a field player keeps from its own end wall
TOO_CLOSE = 9                  # closer than this, a sensor pushes us away

estimate = None   # where we think we stand: [x, y]


def between(low, high, low_is_longer, last):
    # Each reading is the true distance or shorter (something in the way), so we are
    # between `low` and `high`; exactly there when both see their walls. Otherwise the
    # longer reading places us, unless our last estimate says the other way.
    if low >= high:
        return (low + high) / 2
    by_longer = low if low_is_longer else high
    if last is not None:
        kept = min(max(last, low), high)
        if abs(kept - by_longer) > 30:
            return kept
    return by_longer


def where_am_i(front, left, back, right):
    global estimate
    last = estimate
    y = between(-HALF_WIDTH + RADIUS + right, HALF_WIDTH - RADIUS - left, right >= left,
                None if last is None else last[1])
    end = CROSSBAR if abs(y) < GOAL_HALF_WIDTH else 0
    x_back = -HALF_LENGTH + end + RADIUS + back
    x_front = HALF_LENGTH - end - RADIUS - front
    if last is None:
        last_x = x_back if x_back < 0 else x_front   # at the start we stand in our own half
    else:
        last_x = last[0]
    x = between(x_back, x_front, back >= front, last_x)
    # Off the field (sensors see nothing): we come back somewhere else.
    estimate = None if max(front, left, back, right) >= 249 else [x, y]
    return x, y


def allowed(x, y):
    # The nearest place to (x, y) where we may stand.
    max_x = HALF_LENGTH - RADIUS - WALL_MARGIN
    max_y = HALF_WIDTH - RADIUS - WALL_MARGIN
    x = min(max(x, -max_x), max_x)
    y = min(max(y, -max_y), max_y)
    if abs(y) < AREA_HALF_WIDTH + RADIUS and x > AREA_FRONT + RADIUS - 4:
        x = AREA_FRONT + RADIUS - 4            # only partly into their area
    own_limit = RADIUS + 10 if HAS_GOALIE else -RADIUS + 4
    if abs(y) < AREA_HALF_WIDTH + RADIUS + 10 and x < -AREA_FRONT + own_limit:
        x = -AREA_FRONT + own_limit            # out of (or only partly into) our area
    if HAS_GOALIE or DEFENDS:
        x = max(x, -HALF_LENGTH + RADIUS + OWN_END_MARGIN)
    if DEFENDS:
        x = min(x, -RADIUS)
    return x, y


def drive_to(x, y, tx, ty, speed, settle, readings, ball_direction):
    tx, ty = allowed(tx, ty)
    dx, dy = tx - x, ty - y
    d = sqrt(dx * dx + dy * dy)
    speed = speed * min(1, d / settle)
    vx, vy = (dx / d * speed, dy / d * speed) if d > 1e-9 else (0, 0)
    # Near a wall: no further towards it.
    if abs(x) > HALF_LENGTH - RADIUS - WALL_MARGIN and vx * x > 0:
        vx = -15 if x > 0 else 15
    if abs(y) > HALF_WIDTH - RADIUS - WALL_MARGIN and vy * y > 0:
        vy = -15 if y > 0 else 15
    # Turned into the robot's own frame (it faces heading() from the goal we attack).
    h = heading()
    a = radians(degrees(atan2(vy, vx)) - h)
    s = sqrt(vx * vx + vy * vy)
    fx, fy = cos(a) * s, sin(a) * s
    walls = [HALF_LENGTH - RADIUS - x, HALF_WIDTH - RADIUS - y, HALF_LENGTH - RADIUS + x, HALF_WIDTH - RADIUS + y]
    for sensor, facing in [(0, 0), (1, 90), (2, 180), (3, -90)]:
        # A sensor pointing at the ball sees the ball: then only our estimate says where the wall is.
        sees_ball = ball_direction is not None and abs((ball_direction - facing + 540) % 360 - 180) < 20
        gap = walls[sensor] if sees_ball else min(readings[sensor], walls[sensor])
        if gap < TOO_CLOSE:
            cx, cy = cos(radians(facing)), sin(radians(facing))
            towards = fx * cx + fy * cy
            if towards > 0:
                fx, fy = fx - towards * cx, fy - towards * cy
            push = (TOO_CLOSE - gap) / TOO_CLOSE * 60
            fx, fy = fx - cx * push, fy - cy * push
    turn = max(-60, min(60, -h * 0.8))
    drive(degrees(atan2(fy, fx)), min(100, sqrt(fx * fx + fy * fy)), turn)


def ball_distance(strength):
    # How far the ball is, from the seeker's strength (it falls off smoothly with distance).
    near, far = 0.0, 300.0
    for _ in range(24):
        mid = (near + far) / 2
        at_mid = 100 * (1 - mid / 300) / (1 + (mid / 50) * (mid / 50))
        if at_mid > strength:
            near = mid
        else:
            far = mid
    return (near + far) / 2


while True:
    h = heading()
    readings = [distance(0), distance(1), distance(2), distance(3)]
    x, y = where_am_i(*readings)
    seen = ball()
    if seen is None:
        # Out of sight: wait in our half, swaying (a robot that never moves is called damaged).
        sway = 15 if (time() // 2000) % 2 == 0 else -15
        drive_to(x, y, -HALF_LENGTH * 0.35, sway, SPEED * 0.6, 15, readings, None)
        wait(20)
        continue
    direction, strength = seen
    d = ball_distance(strength)
    bx = x + cos(radians(direction + h)) * d
    by = y + sin(radians(direction + h)) * d
    # The line we push the ball along: from the ball to the middle of the goal.
    ax, ay = GOAL_LINE - bx, -by
    length = sqrt(ax * ax + ay * ay)
    ax, ay = ax / length, ay / length
    rx, ry = x - bx, y - by
    behind = -(rx * ax + ry * ay)
    beside = rx * ay - ry * ax
    if behind > BALL_CONTACT - 2 and abs(beside) < 6:
        tx, ty = bx + ax * 20, by + ay * 20             # lined up: through the ball
    elif behind > 0:
        tx, ty = bx - ax * (BALL_CONTACT + 4), by - ay * (BALL_CONTACT + 4)   # onto the line
    else:
        side = 1 if beside >= 0 else -1                  # round the ball, on our side of it
        tx = bx + ay * side * (BALL_CONTACT + 8) - ax * BALL_CONTACT
        ty = by - ax * side * (BALL_CONTACT + 8) - ay * BALL_CONTACT
    drive_to(x, y, tx, ty, SPEED, 4, readings, direction)
    if abs(direction) < 12 and strength > 65 and ax > 0.7:
        kick()
    wait(20)
