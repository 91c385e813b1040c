motors(30, 30)
wait(1500)
x = 1 / 0
