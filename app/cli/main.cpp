#include <cstdio>
int main() { std::puts("dc3dcd " DC3DCD_VERSION); return 0; }
