while True
    motors(50, 50)
