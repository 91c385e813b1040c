# Rescue Line, first reference robot: the same as the built-in bot:line-basic.
# For the lego-small kit: floor sensor 0 is just left of the line, sensor 1 just right.
#
# Over white a floor sensor reads about 90, over black about 6. Whichever side is
# darker is where the line went, so steer that way; the bigger the difference, the
# harder. With white under both sensors the difference is 0 and the robot drives
# straight on: that carries it across gaps in the line and straight over lines that
# cross it.

SPEED = 28   # forward power in percent
GAIN = 0.45  # how hard to steer for each unit of difference

while True:
    left = light(0)
    right = light(1)
    turn = (right - left) * GAIN
    motors(SPEED - turn, SPEED + turn)
    wait(10)
