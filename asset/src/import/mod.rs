//! Importing OBJ and glTF files.
