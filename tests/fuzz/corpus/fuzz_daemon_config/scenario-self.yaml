bus: {backend: simulated, scenario: c.yaml}
name: self
axes:
  - {name: X, plant: {numerator: [0.000691], denominator: [1, -0.9324]}}
  - {name: Y}
