/* Empty stand-in: cffi knows the standard types itself. */
