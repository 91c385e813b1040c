# The first program: drive forward for two seconds, then stop and say hello.
motors(50, 50)
wait(2000)
stop()
print("Hello! I drove for", time(), "ms")
