trial: {samples: 200, reference: c.yaml}
