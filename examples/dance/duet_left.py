# Duet, the robot on the left (robot1). duet_right.py is the same routine with
# every turn mirrored, so the two robots move like reflections of each other.
# Run both:
#   arena run dance-stage --program robot1=examples/dance/duet_left.py \
#       --program robot2=examples/dance/duet_right.py --music waltz
#
# MIRROR is the only difference between the two files: 1 here, -1 there.
MIRROR = 1


def move(n, speed, turn, colour):
    # On beat n: forward at `speed`, turning left by `turn` for MIRROR = 1 (right for -1).
    wait_until_beat(n)
    led(colour)
    motors(speed - turn * MIRROR, speed + turn * MIRROR)


n = 3                              # one waltz bar (3 beats) standing still
while True:
    move(n, 35, 0, "green")        # walk toward the judges
    move(n + 3, 0, 30, "blue")     # turn away from each other
    move(n + 6, 30, 8, "purple")   # glide apart in a curve
    move(n + 12, 0, -30, "red")    # turn back
    move(n + 15, 30, -8, "yellow") # glide together again
    move(n + 21, -35, 0, "cyan")   # step back to the start
    wait_until_beat(n + 24)
    # Meeting in the middle: if the partner is close in front, bow (a shake), else rest.
    if distance(0) < 40:
        led("white")
        shake(1)
    else:
        move(n + 24, 0, 0, "off")
    n = n + 27
