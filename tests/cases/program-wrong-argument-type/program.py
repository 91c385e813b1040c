# drive!
motors("fast", 50)
