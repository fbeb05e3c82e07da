name: misplaced
duration: 5
