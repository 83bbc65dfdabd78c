"""The lecture demos, ``lecNN.py`` = ``Lectures/LecNN_*/demo.py`` (symbolic links in the repository; the
wheel holds copies). Edit the files under ``Lectures/``."""
