? [x, y]
: 1
Ýrial: {samples: foo}
