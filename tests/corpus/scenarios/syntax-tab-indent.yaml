plant:
	P1: 1
