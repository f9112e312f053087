#!/usr/bin/python3
# crc8_reference.py — an independent bit-by-bit CRC-8 SAE J1850 (poly 0x1D, init 0xFF, xor 0xFF)
# for the vectors in test_e2e.cpp: the published check value and the AUTOSAR SWS CRC Library's
# Crc_CalculateCRC8 example table. Prints each vector with its CRC; the test asserts the table's
# published values, this script shows they are what the definition gives.
def crc8(data, init=0xFF):
    reg = init
    for b in data:
        reg ^= b
        for _ in range(8):
            reg = ((reg << 1) ^ 0x1D) & 0xFF if reg & 0x80 else (reg << 1) & 0xFF
    return reg ^ 0xFF

vectors = [b"123456789", bytes([0, 0, 0, 0]), bytes([0xF2, 0x01, 0x83]), bytes([0x0F, 0xAA, 0x00, 0x55]),
           bytes([0x00, 0xFF, 0x55, 0x11]), bytes([0x33, 0x22, 0x55, 0xAA, 0xBB, 0xCC, 0xDD, 0xEE, 0xFF]),
           bytes([0x92, 0x6B, 0x55]), bytes([0xFF, 0xFF, 0xFF, 0xFF])]
for v in vectors:
    print(v.hex(" ").upper(), "->", "0x%02X" % crc8(v))
# profile-1 style: data id 0x06D0 low byte first, then payload bytes 1..7
frame = bytes([0x00, 0x31, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77])
print("data id 0x06D0 + 31 22 33 44 55 66 77 ->", "0x%02X" % crc8(bytes([0xD0, 0x06]) + frame[1:]))
