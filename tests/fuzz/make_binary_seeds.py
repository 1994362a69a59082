#!/usr/bin/env python3
"""Writes the seed corpus of binary_fuzz (tests/fuzz/corpus/binary/): small
synthetic LKJ binary records made from docs/lkj-binary.md (not copies of a real
record). Run from the repository root: python3 tests/fuzz/make_binary_seeds.py"""
import os

def bcd(v, n):
    s = str(v).rjust(2 * n, '0')
    return bytes(int(s[i:i + 2], 16) for i in range(0, 2 * n, 2))

def t(h, m, s):
    return bcd(h, 1) + bcd(m, 1) + bcd(s, 1)

def tkd(h, m, s, km, dist):
    return t(h, m, s) + bcd(km, 4) + bcd(dist, 3)

def header(date=(23, 6, 4), time=(10, 0, 0)):
    b = bytearray(0x110)
    b[0:2] = b'\xB0\xF0'
    b[2:5] = b''.join(bcd(x, 1) for x in date)
    b[5:8] = t(*time)
    b[0x0A:0x0E] = b'    '
    b[0x0E] = 0x02
    b[0x0F:0x11] = bcd(3501, 2)
    b[0x11] = 0x05
    b[0x18:0x1C] = bcd(2118982, 4)
    b[0x22:0x25] = bcd(1529, 3)
    b[0x25:0x28] = bcd(392, 3)
    b[0x34:0x36] = bcd(50, 2)
    b[0x36:0x38] = bcd(624, 2)
    return bytes(b)

def frame(rec, n=[0]):
    n[0] += 1
    return rec + bytes([0x12, (n[0] * 37) % 100 // 10 * 16 + n[0] % 10])

def pad(b):
    return b + b'\x0D' * (-len(b) % 16)

def trip():
    f = [frame(b'\xBF\x24' + t(10, 0, 0) + bytes(10)),
         frame(b'\xED' + tkd(10, 0, 0, 0, 800) + bcd(0, 2) + bcd(69, 2) + b'\x10\x56\x00\x01'
               + bcd(0, 2) + bcd(440, 2) + bcd(0, 2) + bcd(440, 2) + bytes(12)),
         frame(b'\xE6' + tkd(10, 0, 5, 100, 700) + bcd(12, 2) + bcd(80, 2)),
         frame(b'\xF1' + bcd(12, 2) + bcd(80, 2) + bcd(600, 2) + bcd(0, 2) + bcd(0, 2) + bcd(0, 2)),
         frame(b'\xEB' + tkd(10, 0, 9, 150, 650) + bcd(580, 2)),
         frame(b'\xEF' + tkd(10, 0, 10, 160, 640) + bcd(570, 2) + bcd(0, 2)),
         frame(b'\xE3' + tkd(10, 0, 11, 170, 630) + bcd(12, 2) + bcd(80, 2) + b'\x00\x11'),
         frame(b'\xBA\x01' + t(10, 0, 12) + b'\x00\x47'),
         frame(b'\xCE' + tkd(10, 0, 20, 300, 0) + bcd(14, 2) + bcd(80, 2) + b'\x00\x00\x07\x04'
               + b'\x00\x00\x17\x04\x10\x26\x00'),
         frame(b'\xB2\xA1' + t(10, 0, 21) + b'\x11\x22'),
         frame(b'\xE6' + tkd(10, 0, 22, 320, 980) + bcd(16, 2) + bcd(80, 2)),
         frame(b'\xE6' + tkd(10, 0, 23, 330, 970) + bcd(17, 2) + bcd(80, 2)),
         frame(b'\xE6' + tkd(10, 0, 24, 340, 960) + bcd(18, 2) + bcd(80, 2))]
    return header() + b''.join(f)

def midnight():
    f = [frame(b'\xE6' + tkd(23, 59, 59, 0, 0, ) + bcd(10, 2) + bcd(80, 2)),
         frame(b'\xE6' + tkd(0, 0, 1, 10, 0) + bcd(11, 2) + bcd(80, 2))]
    return header((23, 12, 31), (23, 59, 58)) + b''.join(f)

out = os.path.join(os.path.dirname(os.path.abspath(__file__)), 'corpus', 'binary')
os.makedirs(out, exist_ok=True)
for name, data in (('trip.bin', pad(trip())), ('midnight.bin', pad(midnight())),
                   ('cut.bin', trip()[:-5])):
    with open(os.path.join(out, name), 'wb') as fh:
        fh.write(data)
