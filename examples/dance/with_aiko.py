# Dancing with Aiko (scenario dance-performer): a human performer, Aiko, walks along the back of the
# stage, 8 beats each way. The robot turns round to face her, sways on the beat, and waves (a shake and
# a pink light) whenever its distance sensor sees her pass in front of it: a reaction to the sensor, the
# interaction judges reward. In the last part it brings the red gift to the judges.
# Run it:  arena run dance-performer --program robot1=examples/dance/with_aiko.py --music pop-beat


def turn_error(target):
    # How far the compass is from target, from -180 to 180 degrees.
    return (heading() - target + 540) % 360 - 180


def face(target):
    # Turn left on the spot until the compass reads target (0 = north, 90 = west, 180 = the judges).
    motors(-30, 30)
    while abs(turn_error(target)) > 4:
        wait(10)
    stop()


def sees_aiko():
    return distance(0) < 220


def sway_until(b):
    # Sway left and right, a beat each way, until beat b, always back towards north. The moment
    # Aiko comes into view the robot waves at her (a shake in pink), on the beat or not: it reacts to
    # what it senses.
    next_swing = beat()
    calm_until = 0
    while beat() < b:
        if beat() > calm_until and sees_aiko():
            led("pink")
            shake(1)
            led("green")
            calm_until = beat() + 4                 # one wave each time she passes
            next_swing = int(beat()) + 1            # back on the beat
        if beat() >= next_swing:
            if turn_error(0) < 0:
                motors(-20, 20)                     # swing left
            else:
                motors(20, -20)                     # swing right
            next_swing = next_swing + 1
        wait(20)
    stop()


wait_until_beat(2)
face(0)                             # turn round: Aiko is behind us
led("green")
sway_until(140)                     # 34 bars of swaying, waving whenever Aiko passes
led("red")
face(90)                            # look round to the left for the red gift (behind us, to the left) ...
motors(-15, 15)
while distance(0) > 160:
    wait(10)
stop()
motors(40, 40)                      # ... drive to it ...
end = beat() + 16
while distance(0) > 4 and beat() < end:
    wait(20)
wait_beats(4)                       # ... and push it to the front of the stage
stop()
face(180)                           # bow to the judges
n = round(beat()) + 1
for n in range(n, n + 32, 2):
    wait_until_beat(n)
    led("white")
    shake(1)
    led("off")
