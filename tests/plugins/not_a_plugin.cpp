// A shared library without bvhtok's entry points.
extern "C" int some_function() { return 42; }
