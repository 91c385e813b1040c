# A fair program: a big sum once at the start (2 million steps), then a sensing loop with a few hundred steps
# between robot calls. The computing budget must not stop it.
total = 0
for i in range(200000):
    total = total + i * i
while True:
    readings = []
    for k in range(40):
        readings.append(distance(0) + k)
    motors(30, 30)
    wait(10)
