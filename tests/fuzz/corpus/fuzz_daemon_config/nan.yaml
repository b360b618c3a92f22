trial:
  samples: .nan
