# A three-robot story, "The sun, the bee and the flower" (robot1: the sun).
#   arena run dance-stage --music matsuri --program robot1=examples/dance/story/sun.py \
#       --program robot2=examples/dance/story/bee.py --program robot3=examples/dance/story/flower.py
# Act 1 (beats 4-31): the sun rises - it glows and turns slowly, a turn a bar.
# Act 2 (beats 32-63): the bee visits the flower; the sun shines, still.
# Act 3 (beat 64 on): everyone dances together on the same beats.

led("orange")
for n in range(4, 32, 4):          # act 1
    wait_until_beat(n)
    led("yellow" if n % 8 == 0 else "orange")
    motors(-20, 20)
wait_until_beat(32)
stop()
led("yellow")                      # act 2
n = 64
while True:                        # act 3: spin on the first beat of a bar, glow on the third
    wait_until_beat(n)
    led("orange")
    spin(2, 50)
    wait_until_beat(n + 2)
    led("yellow")
    n = n + 4
