bus: {backend: socketcan, interface: "this-name-is-far-too-long"}
