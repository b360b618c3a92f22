trials: 1e400
