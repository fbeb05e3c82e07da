name: cyrillic
simulаtion: {duration: 5}
