simulаtion: {duration: 5}
duration: 5
plant: {PΙ1: 1}
