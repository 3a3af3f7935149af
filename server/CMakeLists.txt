# server: gRPC adapters over env/ and atom/, sessions, limits, the atomd binary.
