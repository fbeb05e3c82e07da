name: truncated
simulation: {duration: 20, period: 0.0