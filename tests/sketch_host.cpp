// Runs firmware_protocol/sensor_board/sensor_board.ino on the host, for
// tests/test_firmware_sketch.py. A stand-in for the few Arduino calls the sketch makes;
// time advances 1 ms per loop() call.
//
// stdin, one command per line:  A <adc>        set what analogRead(A0) returns
//                               L <hex>        bytes arriving on Serial1 (the WindSonic)
//                               T <ms>         run loop() once per ms until millis() = ms
// stdout: every byte the sketch writes to Serial (the frames), raw.
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const uint8_t A0 = 14;
static unsigned long stub_now_ms = 0;
static int stub_adc = 0;

unsigned long millis() { return stub_now_ms; }
int analogRead(uint8_t pin) { return pin == A0 ? stub_adc : 0; }

struct StubSerial {
  uint8_t in[4096];
  size_t in_len = 0;
  size_t in_pos = 0;
  void begin(unsigned long) {}
  int available() { return (int)(in_len - in_pos); }
  int read() { return in_pos < in_len ? in[in_pos++] : -1; }
  size_t write(const uint8_t *bytes, size_t n) { return fwrite(bytes, 1, n, stdout); }
  void push(const uint8_t *bytes, size_t n) {
    if (in_pos == in_len) in_pos = in_len = 0;
    for (size_t i = 0; i < n && in_len < sizeof in; ++i) in[in_len++] = bytes[i];
  }
};
static StubSerial Serial;
static StubSerial Serial1;

#include "sensor_board.ino"

static int hexval(int c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

int main() {
  static char line[8192];
  setup();
  while (fgets(line, sizeof line, stdin)) {
    if (line[0] == 'A') {
      stub_adc = atoi(line + 2);
    } else if (line[0] == 'L') {
      uint8_t bytes[4096];
      size_t n = 0;
      for (const char *p = line + 2; hexval(p[0]) >= 0 && hexval(p[1]) >= 0; p += 2) {
        bytes[n++] = (uint8_t)(hexval(p[0]) * 16 + hexval(p[1]));
      }
      Serial1.push(bytes, n);
    } else if (line[0] == 'T') {
      unsigned long until_ms = strtoul(line + 2, NULL, 10);
      while (stub_now_ms < until_ms) {
        ++stub_now_ms;
        loop();
      }
    }
  }
  fflush(stdout);
  return 0;
}
