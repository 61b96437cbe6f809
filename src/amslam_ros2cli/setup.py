from setuptools import find_packages, setup

package_name = 'amslam_ros2cli'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='amslam developers',
    maintainer_email='amslam-dev@users.noreply.github.com',
    description='A ros2 command (run, topic, node, service, param, bag, interface) on the rclpy graph API, for installs without ros2cli; rosbag2 bags in MCAP storage.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'ros2 = amslam_ros2cli.cli:main',
        ],
    },
)
