# Rescue Line, second reference robot: the same ideas as the built-in bot:line-pro.
# For the lego-rescue kit: floor sensors 0 (far left) ... 4 (far right), distance
# sensors 0 ahead, 1 left, 2 right, a bumper, compass, tilt sensor, camera, gripper.
#
# It follows the line with the two inner sensors (1 and 3) like line_basic.py and
# uses the outer ones (0 and 4) to notice junctions and corners:
#   - green under a left or right sensor just before a junction: turn that way
#     (green on both sides: turn round); no green: straight over, or round a corner
#   - a brick close ahead: back off, turn right, drive an arc round it to the line
#   - no line for a while: look left and right for it
#   - the silver tape: the evacuation zone (see rescue_zone below)

BLACK = 20    # below this a floor sensor is on the line (green reads about 32)
SPEED = 26    # forward power in percent
GAIN = 0.45   # steering for each unit of difference between the inner sensors


def turned_since(start):
    """How far the robot has turned since the compass read `start`, -180 to 180."""
    return (heading() - start + 540) % 360 - 180


def axis(angle):
    """The nearest of the compass directions 0, 90, 180, -90 (the zone's walls run along them)."""
    return round(angle / 90) * 90


def pivot(side, min_deg, told=False, max_ms=4000):
    """Turn on the spot (side 1 = left, -1 = right) at least min_deg, until the middle sensor is on the line.
    A turn told by green markers stops at min_deg + 30 even where the markers hide the line."""
    start = heading()
    began = time()
    motors(-22 * side, 22 * side)
    while time() - began < max_ms:
        turned = abs(turned_since(start))
        if turned >= min_deg and light(2) < BLACK + 7:
            return
        if told and turned >= min_deg + 30:
            return
        wait(10)


def turn_to(target):
    """Turn on the spot to compass heading `target`."""
    error = turned_since(target)
    while abs(error) >= 3:
        power = max(8, min(18, abs(error) * 0.6))
        if error > 0:
            motors(power, -power)   # too far left: turn right
        else:
            motors(-power, power)
        wait(10)
        error = turned_since(target)


def straight(ms, power=SPEED):
    motors(power, power)
    wait(ms)


def go_round_brick():
    straight(400, -25)                       # back off
    start = heading()
    motors(25, -25)                          # a quarter turn right
    while abs(turned_since(start)) < 85:
        wait(10)
    began = time()
    motors(25, 55)                           # an arc to the left, round the brick
    while time() - began < 12000:
        if time() - began > 1000 and (light(3) < BLACK or light(4) < BLACK):
            break
        wait(10)
    straight(250)
    pivot(-1, 15)                            # back onto the line, facing along it


def sweep_for_line():
    """Look up to 70 degrees left, then right, for the line; then carry on straight."""
    start = heading()
    for side, limit in [(1, 70), (-1, -70), (1, 0)]:
        motors(-20 * side, 20 * side)
        # Turn (left while side is 1, right while it is -1) until `limit` degrees from the start.
        while side * (limit - turned_since(start)) > 0:
            if light(2) < BLACK + 7:
                return
            wait(10)


# ---------------------------------------------------------------- evacuation zone

def fetch_victim(want_live):
    """Turn until the camera sees a victim (a live one if want_live, unless a whole turn shows none), drive to it
    and grab it. Returns False if no victim is found in two turns."""
    motors(-15, 15)
    turned = 0
    last = heading()
    found = False
    while turned < 720 and not found:
        seen = camera_victim()
        if seen is not None and (seen[2] == "live" or not want_live or turned > 360):
            found = True
        else:
            wait(10)
            turned = turned + abs(turned_since(last))
            last = heading()
    if not found:
        return False
    lost = 0
    while lost < 30:
        seen = camera_victim()
        if seen is None:
            lost = lost + 1
            motors(8, 8)
        else:
            lost = 0
            angle, distance, kind = seen
            if distance < 7.5 and abs(angle) < 15:
                stop()
                if grab():
                    return True
            power = 12 if distance < 20 else 22
            steer = max(-15, min(15, angle * 0.5))
            motors(power - steer, power + steer)
        wait(10)
    straight(600, -25)
    return fetch_victim(want_live)


def deliver_victim():
    """Carry the victim in the gripper to the evacuation point of its colour and drop it there."""
    corner = "green" if holding() == "live" else "red"
    lost = 1000
    while holding() is not None:
        ahead = distance(0)
        seen = camera_corner(corner)
        if (ahead < 6 or touch(0)) and (seen is not None or lost < 40):
            stop()
            release()
            straight(900, -25)
            return
        if seen is not None:
            lost = 0
            steer = max(-18, min(18, seen[0] * 0.5))
            power = 0 if abs(seen[0]) > 30 else 22
            motors(power - steer, power + steer)
        elif lost < 40:
            lost = lost + 1            # just lost from view: keep going
        else:
            lost = lost + 1
            if ahead < 5:
                motors(-20, -20)
            else:
                motors(-15, 15)        # turn until the corner is in view
        wait(10)


def leave_zone():
    """Follow the walls on the right until an opening whose floor is the black exit tape."""
    straight(100)
    while distance(0) >= 10 and not touch(0):
        wait(10)                      # drive to a wall ...
    along = axis(heading()) + 90
    turn_to(along)                    # ... and turn left along it
    since = time()
    while True:
        floor = [color(1), color(2), color(3)]
        if "black" in floor:
            break
        right = distance(2)
        if ("silver" in floor and time() - since > 1500) or distance(0) < 12:
            along = along + 90         # a wall ahead, or the way in: turn left
            turn_to(along)
            since = time()
        elif right > 35 and time() - since > 1500:
            straight(1100, 30)         # an opening on the right: to its middle ...
            turn_to(along - 90)        # ... and into it
            began = time()
            motors(22, 22)
            while time() - began < 2500 and distance(0) >= 8:
                floor = [color(1), color(2), color(3)]
                if "black" in floor or "silver" in floor:
                    break
                wait(10)
            if "black" in floor:
                break
            along = along + 90         # not the way out: back, and on along the wall
            turn_to(along)
            since = time()
        else:
            wanted = along + max(-20, min(20, (10 - right) * 2))
            steer = max(-15, min(15, -turned_since(wanted) * 0.8))
            motors(30 - steer, 30 + steer)
        wait(10)
    # Over the tape, on until the line beyond it is under a sensor.
    straight(900, 20)
    began = time()
    while time() - began < 1500 and min([light(i) for i in range(5)]) >= BLACK:
        wait(10)


def rescue_zone():
    turn_to(axis(heading()))           # square up with the walls
    began = time()
    motors(25, 25)
    while time() - began < 2500 and distance(0) >= 12:
        wait(10)                       # drive in past the silver tape
    live_saved = 0
    saved = 0
    while saved < 3 and time() - began < 180000:
        if not fetch_victim(live_saved < 2):
            break
        if holding() == "live":
            live_saved = live_saved + 1
        deliver_victim()
        saved = saved + 1
    leave_zone()


# ---------------------------------------------------------------- the line

green_left = -10000
green_right = -10000
junction = -10000
calm_until = 0
last_black = 0

while True:
    now = time()
    l = [light(i) for i in range(5)]
    if min(l) < BLACK:
        last_black = now
    colours = [color(0), color(1), color(3), color(4)]
    if "silver" in colours:
        rescue_zone()
        calm_until = time() + 1500
        last_black = time()
        continue
    # Green just after a junction is that junction's far side, not a marker for the next one.
    if now - junction > 700:
        if "green" in colours[:2]:
            green_left = now
        if "green" in colours[2:]:
            green_right = now
    if now >= calm_until and (distance(0) < 6 or touch(0)):
        go_round_brick()
        calm_until = time() + 1200
        continue
    far_left = l[0] < BLACK
    far_right = l[4] < BLACK
    if far_left or far_right:
        junction = now
        if now >= calm_until:
            left_marker = now - green_left < 900
            right_marker = now - green_right < 900
            green_left = -10000
            green_right = -10000
            if left_marker and right_marker:
                pivot(1, 150, told=True, max_ms=6000)     # a dead end: turn round
                calm_until = time() + 1200
            elif left_marker or right_marker:
                straight(450)                             # onto the junction, then turn
                pivot(1 if left_marker else -1, 60, told=True)
                calm_until = time() + 1200
            elif far_left and far_right:
                straight(250)                             # a crossing: straight over
                calm_until = time() + 500
            else:
                straight(250)                             # a corner, or a junction to cross?
                if light(2) >= BLACK:
                    pivot(1 if far_left else -1, 20)
                    calm_until = time() + 1200
                else:
                    calm_until = time() + 500
            continue
    if now - last_black > 2600:
        sweep_for_line()                                  # lost the line
        last_black = time()
        calm_until = time() + 600
        continue
    power = SPEED * 1.6 if tilt() > 5 else SPEED          # more power up a ramp
    turn = (l[3] - l[1]) * GAIN
    motors(power - turn, power + turn)
    wait(10)
