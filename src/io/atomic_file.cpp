// TODO(helper): being written
