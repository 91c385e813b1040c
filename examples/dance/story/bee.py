# The bee (robot2) in "The sun, the bee and the flower" - see sun.py.
# It waits through act 1, flies to the flower in act 2, blinking, and reacts to what it
# senses: whenever something is close in front it stops at once and buzzes,
# beat or no beat (the rules reward robots that react to their sensors).


def fly_until(b, left, right):
    # Fly with these motor powers until beat b, buzzing at anything close ahead.
    motors(left, right)
    while beat() < b:
        if distance(0) < 50:
            led("orange")
            motors(-30, 30)        # turn away, buzzing
            sound(440, 200)
            wait(300)
            led("yellow")
            motors(left, right)
        wait(50)


led("off")
wait_until_beat(24)                # end of act 1: turn to face the flower (compass 50 degrees, north-west)
motors(-30, 30)
while abs(heading() - 50) > 5:
    wait(10)
stop()
for n in range(32, 64, 2):         # act 2: fly, blinking on the beat
    wait_until_beat(n)
    led("yellow")
    fly_until(n + 1, 35, 35)
    led("off")
    fly_until(n + 2, 35, 35)
wait_until_beat(64)
stop()
n = 64
while True:                        # act 3: together with the others, spinning the other way
    wait_until_beat(n)
    led("yellow")
    spin(2, -50)
    wait_until_beat(n + 2)
    led("off")
    n = n + 4
