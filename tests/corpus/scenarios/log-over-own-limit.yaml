simulation:
  max_log_mib: 1   # the default run logs 3.5 MiB
