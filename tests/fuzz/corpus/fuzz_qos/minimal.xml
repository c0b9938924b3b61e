<dds><profiles><data_writer profile_name="w"/></profiles></dds>
