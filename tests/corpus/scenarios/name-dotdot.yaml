# a name that climbs out of results/: refused with the other input errors
name: ..
