# 1e5 s at 1 ms, every sample logged: 17 GiB of log
simulation: {duration: 100000}
