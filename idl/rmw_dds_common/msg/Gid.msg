# Iron/Jazzy layout (16 bytes). The Humble layout (char[24]) is in idl/humble/.
uint8[16] data
