/* Trajectory rows as CSV text, formatted without holding Python's lock: a run's writer thread
 * then formats one chunk while the loop runs the next, and neither waits for the other. */
#include <stdio.h>

#include "loop.h"

long long ltr_format_rows(const double* table, int rows, int columns, int digits, char* out,
                          long long capacity) {
  long long used = 0;
  for (int r = 0; r < rows; r++) {
    for (int c = 0; c < columns; c++) {
      if (capacity - used < LTR_CSV_CELL) return -1;
      int written = snprintf(out + used, (size_t)(capacity - used), "%.*g%c", digits,
                             table[(long long)r * columns + c], c + 1 < columns ? ',' : '\n');
      if (written < 0 || written >= capacity - used) return -1;
      used += written;
    }
  }
  return used;
}
