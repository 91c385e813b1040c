# Line sumo: the same robot as the built-in bot:line-sumo, in Python.
# Run it:  arena run line-sumo --program left=examples/sumo/line_sumo.py
#
# 1. Follow the line (floor sensors 0 and 1 either side of it) until a sensor sees
#    the blue circle.
# 2. Creep in for 1.4 seconds, then turn on the spot looking for the other robot.
# 3. When the distance sensor sees it within 60 cm, charge at full power.
# 4. Pushed off the circle? Turn back to the compass heading we came in on and
#    drive in again.
# You score a second for every second you are in the circle and the other robot is not.

CREEP_MS = 1400
CHARGE_WITHIN_CM = 60


def on_blue():
    return color(0) == "blue" or color(1) == "blue"


def turned_by(target, heading):
    # How far to turn (-180 .. 180 degrees) to face `target`.
    return (target - heading + 540) % 360 - 180


# 1. Follow the line to the circle.
while not on_blue():
    turn = (light(1) - light(0)) * 0.45
    motors(35 - turn, 35 + turn)
    wait(10)

entered = time()
inward = heading()

while True:
    sees_other = distance(0) < CHARGE_WITHIN_CM or touch(0)
    if sees_other and on_blue():
        motors(100, 100)                      # 3. charge
    elif not on_blue() and time() - entered > 300:
        error = turned_by(inward, heading())  # 4. back in
        if abs(error) < 3:
            motors(35, 35)
        else:
            step = max(8, min(18, abs(error) * 0.6))
            if error < 0:
                step = -step
            motors(-step, step)
    elif time() - entered < CREEP_MS:
        motors(30, 30)                        # 2. creep in
    else:
        motors(-18, 18)                       # 2. look round
    wait(10)
