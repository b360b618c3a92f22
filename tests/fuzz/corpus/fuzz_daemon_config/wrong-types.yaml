{trial: [1, 2], bus: "x", axes: {a: b}}
