? [x, y]
: 1
trial: {samples: foo}
