# proto: the public contract, package atom.v1.
