// Bindings are added once the core compiles.
