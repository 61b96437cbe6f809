from setuptools import find_packages, setup

package_name = 'amslam_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['config/*.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', ['amslam_common/config/fastdds_loopback.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='Shared ROS glue of the amslam nodes: loopback DDS profile, image conversions, service calls.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [],
    },
)
