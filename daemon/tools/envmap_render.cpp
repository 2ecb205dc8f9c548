// Placeholder until the reference-scene work lands; replaced in this session.
int main() { return 0; }
