# a name with a path separator
name: results/../../etc
