bus:
  backend: socketcan
  interface: can0
axes:
  - name: X
    node: 1
    model: {numerator: [0.000691], denominator: [1, -0.9324], na: 2, nb: 3, offset: 0.001}
  - name: Y
    node: 2
    x0: 0.02
    model: {numerator: [0.000980], denominator: [1, -0.9608]}
