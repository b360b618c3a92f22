trial: {samples: 200
