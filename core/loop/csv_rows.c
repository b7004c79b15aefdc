/* Trajectory rows as CSV text, formatted without holding Python's lock: a run's writer thread
 * then formats one chunk while the loop runs the next, and neither waits for the other.
 * The text is Python's "%.12g": the same correctly rounded digits, and nan, inf, -inf spelt
 * as Python spells them (C's printf would write a NaN's sign). Python leaves LC_NUMERIC at
 * "C", so the decimal point is a point. */
#include <math.h>
#include <stdio.h>

#include "loop.h"

static const char* non_finite(double value) {
  if (isnan(value)) return "nan";
  return value > 0 ? "inf" : "-inf";
}

long long ltr_format_rows(const double* table, int rows, int columns, int digits, char* out,
                          long long capacity) {
  long long used = 0;
  for (int r = 0; r < rows; r++) {
    for (int c = 0; c < columns; c++) {
      if (capacity - used < LTR_CSV_CELL) return -1;
      const double value = table[(long long)r * columns + c];
      const char end = c + 1 < columns ? ',' : '\n';
      int written = isfinite(value) ? snprintf(out + used, (size_t)(capacity - used), "%.*g%c",
                                               digits, value, end)
                                    : snprintf(out + used, (size_t)(capacity - used), "%s%c",
                                               non_finite(value), end);
      if (written < 0 || written >= capacity - used) return -1;
      used += written;
    }
  }
  return used;
}
