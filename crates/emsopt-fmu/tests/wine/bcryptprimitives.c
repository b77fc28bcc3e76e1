/* bcryptprimitives.dll for Wine 8.0 (Debian 12), which lacks it: Rust's standard library on
 * Windows (1.78 and later, hence Windows 10 or newer) takes its random seeds from
 * ProcessPrng there. Windows 10 and 11 ship the real DLL; this one only lets the FMU's DLL
 * load under Wine in CI. It answers ProcessPrng with bcrypt's system RNG, as Windows does.
 *
 *   x86_64-w64-mingw32-gcc -shared -O2 -o bcryptprimitives.dll bcryptprimitives.c -lbcrypt */
#include <windows.h>
#include <bcrypt.h>

__declspec(dllexport) BOOL WINAPI ProcessPrng(PBYTE data, SIZE_T len) {
  while (len > 0) {
    ULONG n = len > 0x40000000 ? 0x40000000 : (ULONG)len;
    if (!BCRYPT_SUCCESS(BCryptGenRandom(NULL, data, n, BCRYPT_USE_SYSTEM_PREFERRED_RNG))) {
      return FALSE;
    }
    data += n;
    len -= n;
  }
  return TRUE;
}
