axes:
  - name: X
    plant: {numerator: [1, 2, 3], denominator: [1, 0.1, 0.2, 0.3]}
    model: {na: 3, nb: 3}
