motors(50, 50)
wait(100)
moters(10, 10)
